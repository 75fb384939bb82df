"""The benchmarks of ``rc2 bench NAME``: one module per benchmark, each with ``main(argv) -> int``.

``rc2 bench`` lists every module of this package (its docstring's first line is the summary).
"""
