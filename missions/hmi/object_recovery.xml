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
    <TargetWidth>43.74</TargetWidth>
    <TargetHeight>71.94</TargetHeight>
    <TargetXCentroid>999.99</TargetXCentroid>
    <TargetYCentroid>1481.87</TargetYCentroid>
    <TargetOrientation>-15.44</TargetOrientation>
    <TargetAppearance>16x10:RUNGREFBQ0ZGSj5CQEFBQkdGSUhCNUdHS0dHSzlFQkWUlJSUlJVGSERIlZWUlZWVS0lDS5SUlJSUlElGP0qUlJOUlJRLRD9IlJSUk5SUSEZARJSTk5OUlEdHPUiUlJSTlJRIRkJLlJR9d5STSUNASpSUS0eUlEs+PkeTk5OSk5NKSEMxVUxPTE1SNERDPzxEQ0FDRUNHPz5BSEE8Q0NBRQ</TargetAppearance>
  </Target>
  <Grasp>
    <GraspLength>43.74</GraspLength>
    <GraspP1x>1021.07</GraspP1x>
    <GraspP1y>1476.05</GraspP1y>
    <GraspP2x>978.91</GraspP2x>
    <GraspP2y>1487.7</GraspP2y>
  </Grasp>
</Root>
