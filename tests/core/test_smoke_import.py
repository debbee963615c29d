def test_core_imports_without_bpy():
    import sys
    from offset_inspector.core import bspline, basis, differential  # noqa: F401
    assert "bpy" not in sys.modules
