<scene version="3.0.0">
    <!-- normalmap: a raw BMP normal map over rough plastic (a card) and over diffuse (a sphere),
         a constant one tilting a rough metal card -->
    <integrator type="path"><integer name="max_depth" value="6"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 2, 5" target="0, 0.5, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="96"/><integer name="height" value="64"/><rfilter type="box"/></film>
        <sampler type="independent"><integer name="sample_count" value="16"/></sampler>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.3"/></emitter>
    <texture type="bitmap" id="normals"><string name="filename" value="../data/normals.bmp"/><boolean name="raw" value="true"/></texture>
    <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="4"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.5"/></bsdf></shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="0.9" y="0.7"/><rotate y="1" angle="25"/><translate x="-1.0" y="0.8" z="0.2"/></transform>
        <bsdf type="normalmap"><ref name="normalmap" id="normals"/>
            <bsdf type="roughplastic"><float name="alpha" value="0.15"/><rgb name="diffuse_reflectance" value="0.2, 0.4, 0.7"/></bsdf>
        </bsdf></shape>
    <shape type="sphere"><point name="center" x="0.3" y="0.55" z="0.3"/><float name="radius" value="0.5"/>
        <bsdf type="normalmap"><ref name="normalmap" id="normals"/>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.5, 0.2"/></bsdf>
        </bsdf></shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="0.5" y="0.6"/><rotate y="1" angle="-30"/><translate x="1.4" y="0.7" z="-0.3"/></transform>
        <bsdf type="normalmap"><texture name="normalmap" type="rawconstant"><vector name="value" value="0.65, 0.5, 0.93"/></texture>
            <bsdf type="roughconductor"><string name="material" value="Cu"/><float name="alpha" value="0.25"/></bsdf>
        </bsdf></shape>
    <shape type="sphere"><point name="center" x="0.5" y="3.0" z="1.5"/><float name="radius" value="0.3"/>
        <emitter type="area"><rgb name="radiance" value="30"/></emitter></shape>
</scene>
