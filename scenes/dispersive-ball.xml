<scene version="3.0.0">
    <!-- A ball of SCHOTT N-SF11 glass (index 1.82 at 400 nm, 1.77 at 700) on a white floor,
         lit from the side by a small sphere light: the camera looks down at the floor where the
         ball's caustic falls, with the ball itself out of view, so that the light tracer can
         render a reference of the whole image. Render it with spectral transport (the command
         line's spectral switch); the README's "Spectral transport" compares the path tracer
         and SPPM on it at equal time. -->
    <default name="integrator" value="sppm"/>
    <default name="glass" value="glass-sf11"/>
    <default name="spp" value="64"/>
    <default name="res" value="128"/>
    <integrator type="$integrator"><integer name="max_depth" value="6"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="28"/>
        <transform name="to_world"><lookat origin="-1.1, 2.5, 0.001" target="-1.1, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/><rfilter type="box"/></film>
    </sensor>
    <shape type="sphere">
        <point name="center" x="3" y="1.5" z="0"/><float name="radius" value="0.3"/>
        <emitter type="area"><rgb name="radiance" value="40, 40, 40"/></emitter>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="0.5" z="0"/><float name="radius" value="0.5"/>
        <bsdf type="dielectric"><string name="int_ior" value="$glass"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><rotate x="1" angle="-90"/><scale value="3"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf>
    </shape>
</scene>
