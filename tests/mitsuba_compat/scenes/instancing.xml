<scene version="3.0.0">
    <!-- shapegroup and instance: a group of a smooth OBJ mesh (vertex normals), a sphere and a
         rectangle, placed three times (rotated; scaled non-uniformly, so normals need the
         inverse transpose; scaled, rotated and translated), on a floor outside the group -->
    <integrator type="path"><integer name="max_depth" value="2"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 3, 6" target="0, 0.4, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="64"/><integer name="height" value="64"/><rfilter type="box"/></film>
        <sampler type="independent"><integer name="sample_count" value="16"/></sampler>
    </sensor>
    <emitter type="point"><point name="position" value="2, 5, 3"/><rgb name="intensity" value="40"/></emitter>
    <shape type="shapegroup" id="group">
        <shape type="obj">
            <string name="filename" value="../data/torus.obj"/>
            <transform name="to_world"><rotate x="1" angle="60"/><translate y="0.6"/></transform>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.4, 0.1"/></bsdf>
        </shape>
        <shape type="sphere">
            <point name="center" x="0.8" y="0.3" z="0.3"/><float name="radius" value="0.3"/>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.5, 0.8"/></bsdf>
        </shape>
        <shape type="rectangle">
            <transform name="to_world"><scale value="0.35"/><rotate x="1" angle="-45"/><translate x="-0.8" y="0.4" z="0.2"/></transform>
            <bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.3, 0.8, 0.3"/></bsdf></bsdf>
        </shape>
    </shape>
    <shape type="instance">
        <ref id="group"/>
        <transform name="to_world"><rotate y="1" angle="30"/><translate x="-1.4" z="-0.6"/></transform>
    </shape>
    <shape type="instance">
        <ref id="group"/>
        <transform name="to_world"><scale x="1.4" y="0.7" z="1"/><rotate z="1" angle="10"/><translate x="1.3" y="0.05" z="-1"/></transform>
    </shape>
    <shape type="instance">
        <ref id="group"/>
        <transform name="to_world"><scale value="0.8"/><rotate x="1" angle="-20"/><rotate y="1" angle="-40"/><translate x="0.2" y="0.1" z="1.2"/></transform>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="5"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>
    </shape>
</scene>
