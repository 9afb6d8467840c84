<?xml version="1.0" encoding="UTF-8"?>
<!-- The intervention on the default world, written by the survey loop (docs/survey.md):
     rauvi-cli run missions/survey.mcl; rauvi-cli mosaic; rauvi-cli target MOSAIC --size 0.3,0.19.
     Its pixels are those of that mosaic, whose georeference is mosaic_georef.toml. -->
<Root>
  <Intervention>
    <Type>Object recovery</Type>
  </Intervention>
  <Target>
    <TargetWidth>43.29</TargetWidth>
    <TargetHeight>71.29</TargetHeight>
    <TargetXCentroid>1000.18</TargetXCentroid>
    <TargetYCentroid>1482.01</TargetYCentroid>
    <TargetOrientation>-15.24</TargetOrientation>
  </Target>
  <Grasp>
    <GraspLength>43.29</GraspLength>
    <GraspP1x>1021.07</GraspP1x>
    <GraspP1y>1476.32</GraspP1y>
    <GraspP2x>979.29</GraspP2x>
    <GraspP2y>1487.7</GraspP2y>
  </Grasp>
</Root>
