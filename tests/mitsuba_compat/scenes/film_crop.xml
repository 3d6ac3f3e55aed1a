<scene version="3.0.0">
    <!-- crop window: a 40x24 image of the part of an 80x64 frame at (30, 20) -->
    <integrator type="path"><integer name="max_depth" value="4"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 1, 5" target="0, 0.6, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm">
            <integer name="width" value="80"/><integer name="height" value="64"/>
            <integer name="crop_offset_x" value="30"/><integer name="crop_offset_y" value="20"/>
            <integer name="crop_width" value="40"/><integer name="crop_height" value="24"/>
            <rfilter type="box"/>
        </film>
        <sampler type="independent"><integer name="sample_count" value="16"/></sampler>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.5"/></emitter>
    <shape type="sphere"><point name="center" value="0.3, 0.6, 0"/><float name="radius" value="0.6"/>
        <bsdf type="roughconductor"><string name="material" value="Cu"/><float name="alpha" value="0.2"/></bsdf></shape>
    <shape type="rectangle"><transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><texture name="reflectance" type="checkerboard"><transform name="to_uv"><scale value="8"/></transform></texture></bsdf></shape>
    <shape type="sphere"><point name="center" value="-2, 3, 2"/><float name="radius" value="0.4"/>
        <emitter type="area"><rgb name="radiance" value="30"/></emitter></shape>
</scene>
