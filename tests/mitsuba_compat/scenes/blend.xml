<scene version="3.0.0">
    <!-- blendbsdf: a checkerboard-weighted mix of diffuse and rough plastic on the floor, a
         constant mix of diffuse and rough gold on a sphere, a mix of rough glass and a two-sided
         diffuse. (Mixes with a delta lobe are left out: Mitsuba gives a sample the density of the
         component it picked, not the mixture's, and its MIS is then off by about 0.75 % on
         diffuse + smooth plastic; Caustica's path tracer, photon mapper and SPPM agree.) -->
    <integrator type="path"><integer name="max_depth" value="8"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 2, 5" target="0, 0.5, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="96"/><integer name="height" value="64"/><rfilter type="box"/></film>
        <sampler type="independent"><integer name="sample_count" value="16"/></sampler>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.3"/></emitter>
    <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="4"/></transform>
        <bsdf type="blendbsdf">
            <texture name="weight" type="checkerboard"><float name="color0" value="0.8"/><float name="color1" value="0.2"/>
                <transform name="to_uv"><scale x="6" y="6"/></transform></texture>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.5"/></bsdf>
            <bsdf type="roughplastic"><float name="alpha" value="0.1"/><rgb name="diffuse_reflectance" value="0.1, 0.2, 0.5"/></bsdf>
        </bsdf></shape>
    <shape type="rectangle"><transform name="to_world"><scale value="4"/><translate z="-2"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.4, 0.5, 0.6"/></bsdf></shape>
    <shape type="sphere"><point name="center" x="-0.8" y="0.55" z="0.3"/><float name="radius" value="0.5"/>
        <bsdf type="blendbsdf"><float name="weight" value="0.4"/>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.2, 0.1"/></bsdf>
            <bsdf type="roughconductor"><string name="material" value="Au"/><float name="alpha" value="0.2"/></bsdf>
        </bsdf></shape>
    <shape type="sphere"><point name="center" x="0.8" y="0.55" z="0.3"/><float name="radius" value="0.5"/>
        <bsdf type="blendbsdf"><float name="weight" value="0.5"/>
            <bsdf type="roughdielectric"><float name="alpha" value="0.1"/></bsdf>
            <bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.7, 0.3"/></bsdf></bsdf>
        </bsdf></shape>
    <shape type="sphere"><point name="center" x="0.5" y="3.0" z="1.5"/><float name="radius" value="0.3"/>
        <emitter type="area"><rgb name="radiance" value="30"/></emitter></shape>
</scene>
