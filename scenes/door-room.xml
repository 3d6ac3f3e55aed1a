<!-- A held-out check for the bidirectional integrators: two rooms joined by a door, the only
     light (a small panel on the ceiling) in the far room, the camera in the near one, which is
     lit only through the door. Unidirectional path tracing finds the light only from paths that
     pass the door; bidirectional strategies carry light through it from the light's side. Made
     after bdpt and vcm were settled; nothing was tuned to it.

     Its reference is not in the repository; README.md ("Bidirectional") says how it was made. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="256"/>
    <default name="integrator" value="path"/>
    <default name="max_depth" value="10"/>

    <integrator type="$integrator">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="60"/>
        <transform name="to_world">
            <lookat origin="-3.6, 1.3, 1.6" target="0, 0.8, -0.2" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <bsdf type="twosided" id="white">
        <bsdf type="diffuse"><rgb name="reflectance" value="0.75, 0.74, 0.72"/></bsdf>
    </bsdf>
    <bsdf type="twosided" id="warm">
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.45, 0.3"/></bsdf>
    </bsdf>
    <bsdf type="twosided" id="blue">
        <bsdf type="diffuse"><rgb name="reflectance" value="0.25, 0.35, 0.6"/></bsdf>
    </bsdf>

    <!-- floor, ceiling and outer walls of the 8 x 2.5 x 4 building -->
    <shape type="cube">
        <transform name="to_world"><scale x="4" y="0.05" z="2"/><translate y="-0.05"/></transform>
        <ref id="warm"/>
    </shape>
    <shape type="cube">
        <transform name="to_world"><scale x="4" y="0.05" z="2"/><translate y="2.55"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="cube">
        <transform name="to_world"><scale x="0.05" y="1.25" z="2"/><translate x="-4.05" y="1.25"/></transform>
        <ref id="blue"/>
    </shape>
    <shape type="cube">
        <transform name="to_world"><scale x="0.05" y="1.25" z="2"/><translate x="4.05" y="1.25"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="cube">
        <transform name="to_world"><scale x="4" y="1.25" z="0.05"/><translate y="1.25" z="-2.05"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="cube">
        <transform name="to_world"><scale x="4" y="1.25" z="0.05"/><translate y="1.25" z="2.05"/></transform>
        <ref id="white"/>
    </shape>

    <!-- the dividing wall at x = 0 with a door 0.8 wide and 1.8 high -->
    <shape type="cube">
        <transform name="to_world"><scale x="0.05" y="1.25" z="0.8"/><translate y="1.25" z="-1.2"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="cube">
        <transform name="to_world"><scale x="0.05" y="1.25" z="0.8"/><translate y="1.25" z="1.2"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="cube">
        <transform name="to_world"><scale x="0.05" y="0.35" z="0.4"/><translate y="2.15"/></transform>
        <ref id="white"/>
    </shape>

    <!-- the light: a panel facing down in the far room -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.3" y="0.3"/><rotate x="1" angle="90"/><translate x="2.6" y="2.49" z="0.6"/>
        </transform>
        <ref id="white"/>
        <emitter type="area"><rgb name="radiance" value="60, 55, 48"/></emitter>
    </shape>
</scene>
