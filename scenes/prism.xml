<scene version="3.0.0">
    <!-- A narrow beam of white light (a 0.3° spot) through a 60° prism of N-BAF10 glass,
         entering at 50° from the face's normal, leaves as a spectrum: red bent least (63.6° from
         the exit face's normal at 700 nm), violet most (68.0° at 400 nm), on a white screen
         2.7 units away; the camera looks at the screen. Render it with spectral transport
         (the command line's spectral switch, see the README's "Spectral transport"): the light
         tracer carries the beam through the glass. In RGB transport every colour is bent alike
         and the spot is white. -->
    <default name="integrator" value="ptracer"/>
    <default name="spp" value="64"/>
    <default name="res" value="256"/>
    <default name="glass" value="glass-baf10"/>
    <integrator type="$integrator"><integer name="max_depth" value="6"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="24"/>
        <transform name="to_world"><lookat origin="1.9, 0.7, 2.1" target="3, 0.5, 1.5" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/><rfilter type="box"/></film>
    </sensor>
    <!-- the beam: a spot light of 0.3° aimed at the prism's left face, 50° from its normal -->
    <emitter type="spot">
        <transform name="to_world"><lookat origin="-3.069, 0.5, 0.593" target="-0.25, 0.5, -0.433" up="0, 1, 0"/></transform>
        <rgb name="intensity" value="100, 100, 100"/>
        <float name="cutoff_angle" value="0.15"/>
        <float name="beam_width" value="0.1"/>
    </emitter>
    <shape type="obj">
        <string name="filename" value="meshes/prism.obj"/>
        <boolean name="face_normals" value="true"/>
        <bsdf type="dielectric"><string name="int_ior" value="$glass"/></bsdf>
    </shape>
    <!-- the screen, facing the prism -->
    <shape type="rectangle">
        <transform name="to_world"><scale x="2.5" y="1.2"/><rotate y="1" angle="-90"/><translate x="3" y="1.2" z="0.5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.8, 0.8"/></bsdf>
    </shape>
    <!-- the floor -->
    <shape type="rectangle">
        <transform name="to_world"><rotate x="1" angle="-90"/><scale value="6"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.3, 0.3, 0.3"/></bsdf>
    </shape>
</scene>
