0<scene version="3.0.0">
  <sensor type="perspective"/>
  <emitter type="constant"><rgb name="radiance" value="0.5"/></emitter>
  <emitter type="point"><point name="position" value="0, 2, 2"/><rgb name="intensity" value="3"/></emitter>
  <shape type="obj"><string name="filename" value="mesh.obj"/><boolean name="face_normals" value="true"/></shape>
  <shape type="ply"><string name="filename" value="mesh.ply"/>
    <bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.3"/></bsdf></shape>
  <shape type="serialized"><string name="filename" value="mesh.serialized"/>
    <integer name="shape_index" value="0"/><bsdf type="roughplastic"/></shape>
</scene>
