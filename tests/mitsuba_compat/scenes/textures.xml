<scene version="3.0.0">
    <!-- bitmap textures from BMP and TGA files (sRGB, bilinear, nearest, wrap modes) and rawconstant -->
    <integrator type="path"><integer name="max_depth" value="2"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 0, 6" target="0, 0, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="96"/><integer name="height" value="64"/><rfilter type="box"/></film>
        <sampler type="independent"><integer name="sample_count" value="16"/></sampler>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="1"/></emitter>
    <shape type="rectangle"><transform name="to_world"><scale x="1.2" y="0.9"/><translate x="-1.3" y="0.95"/></transform>
        <bsdf type="diffuse"><texture name="reflectance" type="bitmap"><string name="filename" value="../data/pattern.bmp"/></texture></bsdf></shape>
    <shape type="rectangle"><transform name="to_world"><scale x="1.2" y="0.9"/><translate x="1.3" y="0.95"/></transform>
        <bsdf type="diffuse"><texture name="reflectance" type="bitmap"><string name="filename" value="../data/pattern.tga"/>
            <string name="filter_type" value="nearest"/></texture></bsdf></shape>
    <shape type="rectangle"><transform name="to_world"><scale x="1.2" y="0.9"/><translate x="-1.3" y="-0.95"/></transform>
        <bsdf type="diffuse"><texture name="reflectance" type="bitmap"><string name="filename" value="../data/pattern.tga"/>
            <string name="wrap_mode" value="mirror"/><transform name="to_uv"><scale x="2" y="3"/></transform></texture></bsdf></shape>
    <shape type="rectangle"><transform name="to_world"><scale x="1.2" y="0.9"/><translate x="1.3" y="-0.95"/></transform>
        <bsdf type="diffuse"><texture name="reflectance" type="rawconstant"><vector name="value" value="0.2, 0.5, 0.7"/></texture></bsdf></shape>
</scene>
