<!-- Caustica's built-in scene: Bitterli's Cornell box (CC0) with a glass sphere and a
     mirror sphere in place of the boxes. Rendered by `caustica` with no arguments. -->
<scene version="3.0.0">
    <default name="spp" value="128"/>
    <default name="res" value="400"/>
    <default name="integrator" value="photonmapper"/>
    <default name="max_depth" value="12"/>

    <!-- progressive photon mapping with its default passes of 16 samples per pixel -->
    <integrator type="$integrator">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="19.5"/>
        <transform name="to_world">
            <matrix value="-1 0 0 0 0 1 0 1 0 0 -1 6.8 0 0 0 1"/>
        </transform>
        <sampler type="ldsampler">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="tent"/>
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

    <shape type="sphere">
        <point name="center" x="0.42" y="0.33" z="0.32"/>
        <float name="radius" value="0.33"/>
        <ref id="glass"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="-0.40" y="0.38" z="-0.35"/>
        <float name="radius" value="0.38"/>
        <ref id="mirror"/>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <matrix value="0.235 -1.66103e-008 -7.80685e-009 -0.005 -2.05444e-008 3.90343e-009 -0.0893 1.98 2.05444e-008 0.19 8.30516e-009 -0.03 0 0 0 1"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>
        <emitter type="area">
            <rgb name="radiance" value="17, 12, 4"/>
        </emitter>
    </shape>
</scene>
