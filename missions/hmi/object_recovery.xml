<?xml version="1.0" encoding="UTF-8"?>
<!-- The intervention on the default world, written by the survey loop (docs/survey.md):
     rauvi-cli run missions/survey.mcl; rauvi-cli mosaic; rauvi-cli target MOSAIC --size 0.3,0.19.
     Its pixels are those of that mosaic, whose georeference is mosaic_georef.toml. -->
<Root>
  <Intervention>
    <Type>Object recovery</Type>
  </Intervention>
  <Target>
    <TargetWidth>42.91</TargetWidth>
    <TargetHeight>70.9</TargetHeight>
    <TargetXCentroid>994.47</TargetXCentroid>
    <TargetYCentroid>1473.96</TargetYCentroid>
    <TargetOrientation>-15.16</TargetOrientation>
  </Target>
  <Grasp>
    <GraspLength>42.91</GraspLength>
    <GraspP1x>1015.17</GraspP1x>
    <GraspP1y>1468.35</GraspP1y>
    <GraspP2x>973.76</GraspP2x>
    <GraspP2y>1479.57</GraspP2y>
  </Grasp>
</Root>
