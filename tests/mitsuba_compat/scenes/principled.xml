<scene version="3.0.0">
    <!-- principled: textured metallic/anisotropic/clearcoat/sheen (as Mitsuba's own test), a
         transmissive sphere with spec_tint, a rough metal with flatness; principledthin: a
         leaf-like card with diffuse and specular transmission -->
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
        <bsdf type="principled"><rgb name="base_color" value="0.4, 0.5, 0.6"/><float name="roughness" value="0.7"/><float name="sheen" value="0.5"/></bsdf></shape>
    <shape type="sphere"><point name="center" x="-1.2" y="0.55" z="0.2"/><float name="radius" value="0.5"/>
        <bsdf type="principled">
            <rgb name="base_color" value="0.2, 0.8, 0.1"/>
            <float name="roughness" value="0.15"/>
            <texture name="anisotropic" type="checkerboard"><transform name="to_uv"><scale x="6" y="6"/></transform>
                <float name="color0" value="0.05"/><float name="color1" value="0.8"/></texture>
            <texture name="metallic" type="checkerboard"><transform name="to_uv"><scale x="6" y="6"/></transform>
                <float name="color0" value="0.7"/><float name="color1" value="0.1"/></texture>
            <texture name="clearcoat" type="checkerboard"><transform name="to_uv"><scale x="3" y="3"/></transform>
                <float name="color0" value="0.9"/><float name="color1" value="0.1"/></texture>
            <texture name="sheen" type="checkerboard"><transform name="to_uv"><scale x="3" y="3"/></transform>
                <float name="color0" value="0.2"/><float name="color1" value="0.9"/></texture>
            <float name="specular" value="0.7"/>
        </bsdf></shape>
    <shape type="sphere"><point name="center" x="0.1" y="0.55" z="0.3"/><float name="radius" value="0.5"/>
        <bsdf type="principled">
            <rgb name="base_color" value="0.9, 0.7, 0.5"/><float name="roughness" value="0.3"/>
            <float name="spec_trans" value="0.8"/><float name="spec_tint" value="0.5"/><float name="eta" value="1.45"/>
            <float name="clearcoat" value="0.5"/><float name="clearcoat_gloss" value="0.8"/>
        </bsdf></shape>
    <shape type="sphere"><point name="center" x="1.3" y="0.55" z="0.0"/><float name="radius" value="0.5"/>
        <bsdf type="principled">
            <rgb name="base_color" value="0.8, 0.3, 0.2"/><float name="roughness" value="0.5"/><float name="metallic" value="0.4"/>
            <float name="flatness" value="0.6"/><float name="sheen" value="0.3"/><float name="sheen_tint" value="0.7"/>
        </bsdf></shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="0.6" y="0.4"/><rotate y="1" angle="-20"/><translate x="0.7" y="1.7" z="-1.0"/></transform>
        <bsdf type="principledthin">
            <rgb name="base_color" value="0.3, 0.7, 0.2"/><float name="roughness" value="0.4"/><float name="spec_trans" value="0.4"/>
            <float name="diff_trans" value="0.9"/><float name="eta" value="1.3"/><float name="sheen" value="0.3"/>
            <float name="anisotropic" value="0.3"/><float name="spec_tint" value="0.2"/>
        </bsdf></shape>
    <shape type="sphere"><point name="center" x="0.5" y="3.0" z="2.5"/><float name="radius" value="0.3"/>
        <emitter type="area"><rgb name="radiance" value="30"/></emitter></shape>
</scene>
