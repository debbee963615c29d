"""Formats: the exchange JSON (version 2, trimming loops in (u, v); version 1 still read), the
teapot's .bpt, Blender's knot modes, and the readers of CAD exchange files (issue 12): IGES 5.3
(`iges`, through pyiges), Rhino .3dm (`rhino`, through rhino3dm / OpenNURBS), STEP Part 21
(`step`, our own parser) and the trimming loops they share (`trims`). Each CAD reader returns
(entities, report): BSplineSurfaces (their trimming loops in (u, v) as `trims`) and BSplineCurves,
and report lines naming every entity kind skipped, with its count and reason. Imports only
splines (and core.errors)."""
