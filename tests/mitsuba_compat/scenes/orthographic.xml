<scene version="3.0.0">
    <!-- orthographic sensor: to_world's scale sets the view; near/far clip cut the view -->
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="orthographic">
        <float name="near_clip" value="1"/>
        <float name="far_clip" value="8"/>
        <transform name="to_world">
            <scale x="1.5" y="1.5"/>
            <lookat target="0, 0, 1" origin="-5, 0, 3" up="0, 0, 1"/>
        </transform>
        <film type="hdrfilm"><integer name="width" value="80"/><integer name="height" value="48"/><rfilter type="box"/></film>
        <sampler type="independent"><integer name="sample_count" value="16"/></sampler>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.8"/></emitter>
    <emitter type="point"><point name="position" value="-2, 1, 4"/><rgb name="intensity" value="20"/></emitter>
    <bsdf type="diffuse" id="checks">
        <texture name="reflectance" type="checkerboard"><transform name="to_uv"><scale x="5" y="5"/></transform></texture>
    </bsdf>
    <shape type="rectangle"><transform name="to_world"><scale value="3"/><translate z="1.0"/></transform><ref id="checks"/></shape>
    <shape type="sphere"><point name="center" value="0, 0.5, 1.6"/><float name="radius" value="0.6"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.3, 0.2"/></bsdf></shape>
    <!-- beyond far_clip: must not show -->
    <shape type="sphere"><point name="center" value="6, 0, 1"/><float name="radius" value="2"/></shape>
</scene>
