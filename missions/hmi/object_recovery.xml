<?xml version="1.0" encoding="UTF-8"?>
<!-- The intervention on the default world, written by the survey loop (docs/survey.md):
     rauvi-cli run missions/survey.mcl; rauvi-cli mosaic; rauvi-cli target MOSAIC --size 0.3,0.19
     (scripts/survey_loop.sh w1 1 12.0 -4.0 -0.26625 "[0.05, 0.0, 0.0]"). TargetAppearance is
     the target cropped from the mosaic, which SearchObject compares the camera's candidates with.
     Its pixels are those of that mosaic, whose georeference is mosaic_georef.toml. -->
<Root>
  <Intervention>
    <Type>Object recovery</Type>
  </Intervention>
  <Target>
    <TargetWidth>43.92</TargetWidth>
    <TargetHeight>72.19</TargetHeight>
    <TargetXCentroid>1004.26</TargetXCentroid>
    <TargetYCentroid>1487.35</TargetYCentroid>
    <TargetOrientation>-15.23</TargetOrientation>
    <TargetAppearance>16x10:SEdISEREREhGSkFEQ0JCQ0hHSkxDOEhJTEpMRzdGQ0aRkZKSk5NJSEVKlpaXlpaWSElETJaWlpWVlUhGP0mVlpWVlZVLQ0BIlZWVlJWVSkZBRpWVlZSVlUlHPkiVlZSUlZVHRkJLlZV5fZWURkRBSpWVUFGVlEg9PkSVlZWUlZVKRkMxUk9RSU9RNkREPj1EQ0BCQ0JGPz5ASEE9RERCRQ</TargetAppearance>
  </Target>
  <Grasp>
    <GraspLength>43.92</GraspLength>
    <GraspP1x>1025.45</GraspP1x>
    <GraspP1y>1481.58</GraspP1y>
    <GraspP2x>983.07</GraspP2x>
    <GraspP2y>1493.12</GraspP2y>
  </Grasp>
</Root>
