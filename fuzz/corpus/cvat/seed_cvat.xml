<?xml version="1.0" encoding="utf-8"?>
<annotations>
  <version>1.1</version>
  <meta>
    <task>
      <id>7</id>
      <name>street</name>
      <size>10</size>
      <mode>interpolation</mode>
      <labels>
        <label><name>car</name><attributes></attributes></label>
        <label><name>person</name><attributes></attributes></label>
      </labels>
      <original_size>
        <width>640</width>
        <height>480</height>
      </original_size>
      <source>street.mp4</source>
    </task>
  </meta>
  <track id="0" label="car" source="manual">
    <box frame="0" outside="0" occluded="0" keyframe="1" xtl="10.00" ytl="20.00" xbr="50.00" ybr="40.00" z_order="0">
    </box>
    <box frame="1" outside="0" occluded="1" keyframe="0" xtl="12.00" ytl="20.00" xbr="52.00" ybr="40.00" z_order="0">
    </box>
    <box frame="2" outside="1" occluded="0" keyframe="1" xtl="14.00" ytl="20.00" xbr="54.00" ybr="40.00" z_order="0">
    </box>
  </track>
  <track id="1" label="person" source="manual">
    <box frame="3" outside="0" occluded="0" keyframe="1" xtl="100" ytl="100" xbr="110" ybr="130" z_order="0"/>
    <box frame="6" outside="0" occluded="0" keyframe="1" xtl="130" ytl="100" xbr="140" ybr="130" z_order="0"/>
    <box frame="7" outside="1" occluded="0" keyframe="1" xtl="130" ytl="100" xbr="140" ybr="130" z_order="0"/>
  </track>
</annotations>
