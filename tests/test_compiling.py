import importlib.util
import warnings

import numba
import pytest

from tabq.compiling import _warn_of_no_cache, cached_njit


def functions_numba_cannot_cache():
    """Two functions whose source is no file: numba finds no folder to cache them in, as it
    finds none for tabq installed read-only for a user without a writable home."""
    namespace = {}
    source = "def double(x):\n    return 2 * x\n\ndef square(x):\n    return x * x\n"
    exec(compile(source, "<no file>", "exec"), namespace)
    return namespace["double"], namespace["square"]


def test_numba_refuses_to_cache_a_function_it_has_no_folder_for():
    double, _ = functions_numba_cannot_cache()
    with pytest.raises(RuntimeError, match="cannot cache function 'double': no locator"):
        numba.njit(cache=True)(double)


def test_such_a_function_compiles_in_memory_with_one_warning():
    double, square = functions_numba_cannot_cache()
    _warn_of_no_cache.cache_clear()  # as in a new process
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        compiled = [
            cached_njit(nogil=True)(double),  # two places that compile: still one warning
            cached_njit()(square),
        ]
    assert [str(w.message) for w in caught] == [
        "numba finds no folder it can write its cache to, so tabq compiles its loops again "
        "in every process; set NUMBA_CACHE_DIR to a writable folder to keep them"
    ]
    assert caught[0].filename == __file__  # the place that decorated the function
    assert [f(21) for f in compiled] == [42, 441]
    assert [f.signatures for f in compiled] == [[(numba.int64,)], [(numba.int64,)]]
    assert compiled[0].targetoptions["nogil"]


def test_a_function_in_a_file_is_cached_beside_it(tmp_path):
    (tmp_path / "triple.py").write_text("def triple(x):\n    return 3 * x\n")
    spec = importlib.util.spec_from_file_location("triple", tmp_path / "triple.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert cached_njit()(module.triple)(14) == 42
    assert sorted(p.suffix for p in (tmp_path / "__pycache__").glob("triple.triple-*")) == [
        ".nbc",
        ".nbi",
    ]
