<!-- A held-out check for the photon mapper: a room with a glass cube, a mirror sphere, a small
     glass sphere and a small spherical light, made after the photon mapper's defaults were
     settled. No parameter was tuned to it; its first comparison exposed a max_depth bug, fixed
     with a test against the path tracer. Walls and floor: Bitterli's Cornell box (CC0).

     Its reference is not in the repository (780 KB); README.md says how to make it with
     ../shared/tools/render_reference.py (Mitsuba 3.9.1, llvm_ad_rgb, box filter, max_depth 8:
     18 240 spp in 898 s on two cores). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="256"/>
    <default name="integrator" value="path"/>
    <default name="max_depth" value="8"/>

    <integrator type="$integrator">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="19.5"/>
        <transform name="to_world">
            <matrix value="-1 0 0 0 0 1 0 1 0 0 -1 6.8 0 0 0 1"/>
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
        <bsdf type="diffuse"><rgb name="reflectance" value="0.725, 0.71, 0.68"/></bsdf>
    </bsdf>
    <bsdf type="twosided" id="red">
        <bsdf type="diffuse"><rgb name="reflectance" value="0.63, 0.065, 0.05"/></bsdf>
    </bsdf>
    <bsdf type="twosided" id="green">
        <bsdf type="diffuse"><rgb name="reflectance" value="0.14, 0.45, 0.091"/></bsdf>
    </bsdf>
    <bsdf type="dielectric" id="glass">
        <string name="int_ior" value="bk7"/>
    </bsdf>
    <bsdf type="conductor" id="mirror">
        <string name="material" value="none"/>
    </bsdf>

    <shape type="rectangle">
        <transform name="to_world">
            <matrix value="-4.37114e-008 1 4.37114e-008 0 0 -8.74228e-008 2 0 1 4.37114e-008 1.91069e-015 0 0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <matrix value="-1 7.64274e-015 -1.74846e-007 0 8.74228e-008 8.74228e-008 -2 2 0 -1 -4.37114e-008 0 0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <matrix value="1.91069e-015 1 1.31134e-007 0 1 3.82137e-015 -8.74228e-008 1 -4.37114e-008 1.31134e-007 -2 -1 0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <matrix value="4.37114e-008 -1.74846e-007 2 1 1 3.82137e-015 -8.74228e-008 1 3.82137e-015 1 2.18557e-007 0 0 0 0 1"/>
        </transform>
        <ref id="green"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <matrix value="-4.37114e-008 8.74228e-008 -2 -1 1 3.82137e-015 -8.74228e-008 1 0 -1 -4.37114e-008 0 0 0 0 1"/>
        </transform>
        <ref id="red"/>
    </shape>

    <shape type="cube">
        <transform name="to_world"><scale value="0.22"/><rotate y="1" angle="30"/><translate x="0.45" y="0.22" z="0.25"/></transform>
        <ref id="glass"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="-0.45" y="0.32" z="-0.2"/>
        <float name="radius" value="0.32"/>
        <ref id="mirror"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.05" y="0.15" z="0.55"/>
        <float name="radius" value="0.15"/>
        <ref id="glass"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.1" y="1.75" z="-0.1"/>
        <float name="radius" value="0.06"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>
        <emitter type="area"><rgb name="radiance" value="90, 75, 55"/></emitter>
    </shape>
</scene>
