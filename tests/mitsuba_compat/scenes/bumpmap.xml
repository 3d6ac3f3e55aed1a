<scene version="3.0.0">
    <!-- bumpmap: a raw BMP height field over rough plastic on a sphere, over diffuse on a
         rectangle (scale 0.02, inside twosided) and over rough gold on a torus mesh with uvs -->
    <integrator type="path"><integer name="max_depth" value="6"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 2, 5" target="0, 0.5, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="96"/><integer name="height" value="64"/><rfilter type="box"/></film>
        <sampler type="independent"><integer name="sample_count" value="16"/></sampler>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.3"/></emitter>
    <texture type="bitmap" id="height"><string name="filename" value="../data/bumps.bmp"/><boolean name="raw" value="true"/></texture>
    <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="4"/></transform>
        <bsdf type="twosided"><bsdf type="bumpmap"><ref id="height"/><float name="scale" value="0.02"/>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.5, 0.4"/></bsdf></bsdf></bsdf></shape>
    <shape type="sphere"><point name="center" x="-0.9" y="0.6" z="0.3"/><float name="radius" value="0.6"/>
        <bsdf type="bumpmap"><ref id="height"/><float name="scale" value="0.05"/>
            <bsdf type="roughplastic"><rgb name="diffuse_reflectance" value="0.2, 0.4, 0.8"/><float name="alpha" value="0.15"/></bsdf>
        </bsdf></shape>
    <shape type="obj"><string name="filename" value="../data/torus.obj"/>
        <transform name="to_world"><rotate x="1" angle="-60"/><scale value="1.2"/><translate x="1.1" y="0.7" z="0"/></transform>
        <bsdf type="bumpmap"><ref id="height"/><float name="scale" value="0.03"/>
            <bsdf type="roughconductor"><string name="material" value="Au"/><float name="alpha" value="0.2"/></bsdf>
        </bsdf></shape>
    <shape type="sphere"><point name="center" x="0.5" y="3.0" z="2.5"/><float name="radius" value="0.3"/>
        <emitter type="area"><rgb name="radiance" value="30"/></emitter></shape>
</scene>
