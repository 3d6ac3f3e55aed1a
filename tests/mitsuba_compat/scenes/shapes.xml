<scene version="3.0.0">
    <!-- cylinder (p0/p1/radius; a non-uniform to_world; flip_normals, open ends) and serialized
         meshes (shape_index, vertex normals and uvs, face_normals) -->
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 2.5, 7" target="0, 0.3, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="96"/><integer name="height" value="64"/><rfilter type="box"/></film>
        <sampler type="independent"><integer name="sample_count" value="16"/></sampler>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.6"/></emitter>
    <emitter type="point"><point name="position" value="2, 4, 3"/><rgb name="intensity" value="30"/></emitter>
    <bsdf type="twosided" id="checks"><bsdf type="diffuse">
        <texture name="reflectance" type="checkerboard"><rgb name="color0" value="0.8"/><rgb name="color1" value="0.1"/>
            <transform name="to_uv"><scale x="6" y="3"/></transform></texture></bsdf></bsdf>
    <shape type="cylinder">
        <transform name="to_world"><scale x="0.5" y="0.8" z="1.5"/><rotate x="1" angle="-80"/><rotate y="1" angle="20"/><translate x="-2" y="-0.3"/></transform>
        <ref id="checks"/>
    </shape>
    <shape type="cylinder">
        <point name="p0" value="-0.6, -0.5, -0.5"/><point name="p1" value="-0.3, 1.2, -0.8"/><float name="radius" value="0.35"/>
        <boolean name="flip_normals" value="true"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.6, 0.3"/></bsdf>
    </shape>
    <shape type="serialized">
        <string name="filename" value="../data/two.serialized"/><integer name="shape_index" value="1"/>
        <transform name="to_world"><rotate x="1" angle="60"/><translate x="1.2" y="0.3"/></transform>
        <ref id="checks"/>
    </shape>
    <shape type="serialized">
        <string name="filename" value="../data/two.serialized"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world"><scale value="0.6"/><rotate y="1" angle="-30"/><translate x="0.4" y="0.6" z="-1.5"/></transform>
        <ref id="checks"/>
    </shape>
    <shape type="rectangle"><transform name="to_world"><scale value="5"/><rotate x="1" angle="-90"/><translate y="-0.6"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape>
</scene>
