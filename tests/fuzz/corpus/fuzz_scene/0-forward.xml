0<scene version="3.0.0">
  <default name="spp" value="4"/>
  <sensor type="perspective"><float name="fov" value="45"/>
    <transform name="to_world"><lookat origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
    <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/></film>
  </sensor>
  <integrator type="path"><integer name="max_depth" value="6"/></integrator>
  <shape type="rectangle"><ref id="lamp"/><ref id="white"/></shape>
  <shape type="cube"><ref id="white"/>
    <transform name="to_world"><scale value="0.5"/><rotate value="0, 1, 0" angle="30"/>
      <translate z="-1"/></transform></shape>
  <shape type="sphere"><point name="center" x="1" y="0" z="0"/><float name="radius" value="0.3"/>
    <bsdf type="roughconductor"><string name="material" value="Au"/></bsdf></shape>
  <emitter type="area" id="lamp"><spectrum name="radiance" value="400:1, 700:3"/></emitter>
  <bsdf type="twosided" id="white"><bsdf type="diffuse">
    <spectrum name="reflectance" value="0.7"/></bsdf></bsdf>
</scene>
