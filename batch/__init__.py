"""The batch command: `python <repo> SUBCOMMAND ...` and `blender --command offset_inspector
SUBCOMMAND ...` run the same parser (cli: convert, offset, diagnose, render, demo) on files
rather than on a Blender selection; its inputs are read and checked and its output folders
made by `inputs`, the inspection behind diagnose / render is `inspect` (of a library of
models, on worker processes: `library`), the tour is `demo`. It uses the engine (core) and the
Blender side (bridge).
"""
