0<scene version="0.6.0">
  <sensor type="perspective"><string name="fovAxis" value="smaller"/>
    <transform name="toWorld"><matrix value="1 0 0  0 1 0  0 0 1"/><translate z="-4"/></transform>
  </sensor>
  <integrator type="path"><integer name="maxDepth" value="4"/><integer name="rrDepth" value="2"/></integrator>
  <shape type="rectangle"><bsdf type="diffuse"><rgb name="diffuseReflectance" value="0.4"/></bsdf>
    <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>
  <shape type="disk"><transform name="toWorld"><rotate x="1" angle="90"/></transform>
    <bsdf type="dielectric"><float name="intIOR" value="1.5"/><float name="extIOR" value="1"/></bsdf></shape>
  <shape type="rectangle"><bsdf type="diffuse"><texture name="reflectance" type="checkerboard">
    <float name="uoffset" value="0.5"/><float name="vscale" value="2"/></texture></bsdf></shape>
</scene>
