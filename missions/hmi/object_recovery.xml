<?xml version="1.0" encoding="UTF-8"?>
<!-- The intervention on the default world, written by the survey loop (docs/survey.md):
     rauvi-cli run missions/survey.mcl; rauvi-cli mosaic; rauvi-cli target MOSAIC --size 0.3,0.19.
     Its pixels are those of that mosaic, whose georeference is mosaic_georef.toml. -->
<Root>
  <Intervention>
    <Type>Object recovery</Type>
  </Intervention>
  <Target>
    <TargetWidth>43.31</TargetWidth>
    <TargetHeight>71.4</TargetHeight>
    <TargetXCentroid>999.22</TargetXCentroid>
    <TargetYCentroid>1482.1</TargetYCentroid>
    <TargetOrientation>-15.3</TargetOrientation>
  </Target>
  <Grasp>
    <GraspLength>43.31</GraspLength>
    <GraspP1x>1020.11</GraspP1x>
    <GraspP1y>1476.38</GraspP1y>
    <GraspP2x>978.33</GraspP2x>
    <GraspP2y>1487.82</GraspP2y>
  </Grasp>
</Root>
