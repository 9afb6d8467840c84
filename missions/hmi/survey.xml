<?xml version="1.0" encoding="UTF-8"?>
<!-- The HMI's survey request: the area the operator marked (a rectangle, metres in the
     mission frame: north, east of the launch point), the altitude and the overlap between
     neighbouring tracks. This one is the area around the default world's object
     (missions/survey.params.toml). -->
<Root>
  <Survey>
    <Area>
      <NorthMin>8</NorthMin>
      <EastMin>-7</EastMin>
      <NorthMax>16</NorthMax>
      <EastMax>-1</EastMax>
    </Area>
    <Altitude>2.5</Altitude>
    <Overlap>0.5</Overlap>
  </Survey>
</Root>
