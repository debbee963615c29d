"""Readers of CAD exchange files into engine entities (issue 12): IGES 5.3 (`iges`, through
pyiges), Rhino .3dm (`rhino`, through rhino3dm / OpenNURBS) and the trimming loops they share
(`trims`). Each reader returns (entities, report): BSplineSurfaces (with their trimming loops in
(u, v) as `trims`) and BSplineCurves, and report lines naming every entity kind skipped, with
its count and reason."""
