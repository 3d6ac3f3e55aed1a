<scene version="3.0.0">
    <!-- textured roughness: a bitmap alpha on rough aluminium, checkerboard alpha_u with a
         constant alpha_v (anisotropic) on rough copper, a checkerboard alpha on rough glass;
         a textured eta with a constant k on a rough metal card -->
    <integrator type="path"><integer name="max_depth" value="8"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 2, 5" target="0, 0.5, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="96"/><integer name="height" value="64"/><rfilter type="box"/></film>
        <sampler type="independent"><integer name="sample_count" value="16"/></sampler>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.3"/></emitter>
    <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="4"/></transform>
        <bsdf type="diffuse"><texture name="reflectance" type="checkerboard"><transform name="to_uv"><scale x="8" y="8"/></transform></texture></bsdf></shape>
    <shape type="rectangle"><transform name="to_world"><scale value="4"/><translate z="-2"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.4, 0.5, 0.6"/></bsdf></shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="0.9" y="0.7"/><rotate y="1" angle="25"/><translate x="-1.1" y="0.8" z="0.2"/></transform>
        <bsdf type="roughconductor"><string name="material" value="Al"/><string name="distribution" value="ggx"/>
            <texture name="alpha" type="bitmap"><string name="filename" value="../data/pattern.bmp"/><boolean name="raw" value="true"/></texture>
        </bsdf></shape>
    <shape type="sphere"><point name="center" x="0.1" y="0.55" z="0.3"/><float name="radius" value="0.5"/>
        <bsdf type="roughconductor"><string name="material" value="Cu"/><float name="alpha_v" value="0.05"/>
            <texture name="alpha_u" type="checkerboard"><float name="color0" value="0.4"/><float name="color1" value="0.05"/>
                <transform name="to_uv"><scale x="6" y="3"/></transform></texture>
        </bsdf></shape>
    <shape type="sphere"><point name="center" x="1.3" y="0.55" z="0.0"/><float name="radius" value="0.5"/>
        <bsdf type="roughdielectric"><texture name="alpha" type="checkerboard"><float name="color0" value="0.3"/><float name="color1" value="0.02"/>
                <transform name="to_uv"><scale x="4" y="2"/></transform></texture></bsdf></shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="0.6" y="0.4"/><translate x="0.9" y="1.7" z="-1.2"/></transform>
        <bsdf type="roughconductor"><float name="alpha" value="0.2"/><rgb name="k" value="3.0, 2.5, 2.0"/>
            <texture name="eta" type="checkerboard"><rgb name="color0" value="0.2, 0.4, 0.9"/><rgb name="color1" value="0.9, 0.6, 0.3"/>
                <transform name="to_uv"><scale x="3" y="2"/></transform></texture>
        </bsdf></shape>
    <shape type="sphere"><point name="center" x="0.5" y="3.0" z="1.5"/><float name="radius" value="0.3"/>
        <emitter type="area"><rgb name="radiance" value="30"/></emitter></shape>
</scene>
