<scene version="3.0.0">
    <!-- mask: a checkerboard opacity over a two-sided diffuse card, a constant opacity over a
         rough metal sphere; shadows of both on the floor from a sphere light -->
    <integrator type="path"><integer name="max_depth" value="-1"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 2, 5" target="0, 0.5, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="96"/><integer name="height" value="64"/><rfilter type="box"/></film>
        <sampler type="independent"><integer name="sample_count" value="16"/></sampler>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.3"/></emitter>
    <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="4"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.6"/></bsdf></shape>
    <shape type="rectangle"><transform name="to_world"><scale value="4"/><translate z="-2"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.4, 0.5, 0.6"/></bsdf></shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="0.9" y="0.7"/><rotate y="1" angle="25"/><translate x="-0.8" y="0.8" z="0.2"/></transform>
        <bsdf type="mask">
            <texture name="opacity" type="checkerboard"><rgb name="color0" value="0.9"/><rgb name="color1" value="0.15"/>
                <transform name="to_uv"><scale x="4" y="3"/></transform></texture>
            <bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.2, 0.1"/></bsdf></bsdf>
        </bsdf></shape>
    <shape type="sphere"><point name="center" x="0.8" y="0.55" z="0.3"/><float name="radius" value="0.5"/>
        <bsdf type="mask"><float name="opacity" value="0.4"/>
            <bsdf type="roughconductor"><string name="material" value="Au"/><float name="alpha" value="0.2"/></bsdf>
        </bsdf></shape>
    <shape type="sphere"><point name="center" x="0.5" y="3.0" z="1.5"/><float name="radius" value="0.3"/>
        <emitter type="area"><rgb name="radiance" value="30"/></emitter></shape>
</scene>
