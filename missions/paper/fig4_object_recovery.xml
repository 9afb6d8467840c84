<?xml version="1.0" encoding="UTF-8"?>
<Root>
  <Intervention>
    <Type>Object recovery</Type>
  </Intervention>
  <Target>
    <TargetWidth>103</TargetWidth>
    <TargetHeight>161</TargetHeight>
    <TargetXCentroid>744</TargetXCentroid>
    <TargetYCentroid>372</TargetYCentroid>
    <TargetOrientation>-15,2551</TargetOrientation>
  </Target>
  <Grasp>
    <GraspLength>76,5310394545899</GraspLength>
    <GraspPlx>715</GraspPlx>
    <GraspPly>348</GraspPly>
    <GraspP2x>791</GraspP2x>
    <GraspP2y>357</GraspP2y>
  </Grasp>
</Root>
