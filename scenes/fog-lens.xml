<!-- A volumetric caustic: a spotlight shines through a glass ball into a foggy room and the ball
     focuses its beam into a bright cone in the fog and a spot on the floor. The camera stands in
     the fog. Light reaches the cone only through the glass, so a path tracer finds it by
     chance (shadow rays are blocked by the glass); the volume photon map carries it.

     Render with SPPM, progressive volumetric photon mapping (256 iterations by default, or any
     time budget given on the command line); the README gives the commands and times.
-->
<scene version="3.0.0">
    <default name="spp" value="256"/>
    <default name="res" value="256"/>
    <default name="integrator" value="sppm"/>

    <integrator type="$integrator">
        <integer name="max_depth" value="12"/>
    </integrator>

    <medium type="homogeneous" id="fog">
        <rgb name="sigma_t" value="0.25"/>
        <rgb name="albedo" value="0.9"/>
        <phase type="hg"><float name="g" value="0.3"/></phase>
    </medium>

    <sensor type="perspective">
        <float name="fov" value="55"/>
        <transform name="to_world">
            <lookat origin="2.2, 1.1, 3.0" target="-0.2, 0.8, 0" up="0, 1, 0"/>
        </transform>
        <ref id="fog"/>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <bsdf type="diffuse" id="wall"><rgb name="reflectance" value="0.6, 0.6, 0.58"/></bsdf>

    <!-- the room: a box 6 x 3 x 6 seen from inside (normals inward), fog on the inside -->
    <shape type="cube">
        <transform name="to_world"><scale x="3" y="1.5" z="3"/><translate y="1.5"/></transform>
        <boolean name="flip_normals" value="true"/>
        <ref id="wall"/>
        <ref name="exterior" id="fog"/>
    </shape>

    <!-- the lens -->
    <shape type="sphere">
        <point name="center" x="0" y="1.2" z="0"/>
        <float name="radius" value="0.45"/>
        <bsdf type="dielectric"><float name="int_ior" value="1.5"/></bsdf>
        <ref name="exterior" id="fog"/>
    </shape>

    <!-- a spotlight above the lens, pointing straight down through it -->
    <emitter type="spot">
        <transform name="to_world"><lookat origin="0, 2.9, 0" target="0, 0, 0" up="1, 0, 0"/></transform>
        <rgb name="intensity" value="150"/>
        <float name="cutoff_angle" value="12"/>
        <float name="beam_width" value="10"/>
        <ref id="fog"/>
    </emitter>

    <!-- a dim fill light so the room is not black -->
    <emitter type="point">
        <point name="position" x="-2.2" y="2.6" z="2.2"/>
        <rgb name="intensity" value="5"/>
        <ref id="fog"/>
    </emitter>
</scene>
