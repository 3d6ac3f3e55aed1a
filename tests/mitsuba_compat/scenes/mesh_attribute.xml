<scene version="3.0.0">
    <!-- mesh_attribute: PLY vertex colours as a diffuse reflectance, a PLY face weight
         as a blendbsdf weight, as Mitsuba's own render tests use them -->
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 1, 5" target="0, 0.2, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="96"/><integer name="height" value="64"/><rfilter type="box"/></film>
        <sampler type="independent"><integer name="sample_count" value="16"/></sampler>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.3"/></emitter>
    <emitter type="directional"><vector name="direction" value="-0.3, -1, -0.5"/><rgb name="irradiance" value="2"/></emitter>
    <texture type="mesh_attribute" id="colors"><string name="name" value="vertex_color"/></texture>
    <texture type="mesh_attribute" id="weights"><string name="name" value="face_weight"/></texture>
    <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="4"/><translate y="-1"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape>
    <shape type="ply"><string name="filename" value="../data/attributes.ply"/>
        <transform name="to_world"><translate x="-1.1"/></transform>
        <bsdf type="diffuse"><ref name="reflectance" id="colors"/></bsdf></shape>
    <shape type="ply"><string name="filename" value="../data/attributes.ply"/>
        <transform name="to_world"><translate x="1.1"/></transform>
        <bsdf type="blendbsdf"><ref name="weight" id="weights"/>
            <bsdf type="diffuse"><rgb name="reflectance" value="0, 0.5, 0.5"/></bsdf>
            <bsdf type="roughconductor"><string name="material" value="Au"/><float name="alpha" value="0.2"/></bsdf>
        </bsdf></shape>
</scene>
