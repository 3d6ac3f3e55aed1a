<scene version="3.0.0">
    <!-- a projector throwing a TGA pattern on the back wall (fov along x, the texture's aspect
         ratio 2:1, scale), a spot light with a BMP texture on the floor -->
    <integrator type="path"><integer name="max_depth" value="4"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <transform name="to_world"><lookat origin="0, 1.5, 5" target="0, 0.6, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="96"/><integer name="height" value="64"/><rfilter type="box"/></film>
        <sampler type="independent"><integer name="sample_count" value="16"/></sampler>
    </sensor>
    <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="4"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf></shape>
    <shape type="rectangle"><transform name="to_world"><scale value="4"/><translate z="-2"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf></shape>
    <emitter type="projector">
        <transform name="to_world"><lookat origin="0.5, 1.2, 3" target="0, 1.4, -2" up="0, 1, 0"/></transform>
        <float name="fov" value="35"/><float name="scale" value="12"/>
        <texture name="irradiance" type="bitmap"><string name="filename" value="../data/pattern.tga"/></texture>
    </emitter>
    <emitter type="spot">
        <transform name="to_world"><lookat origin="-1, 2.5, 1" target="-0.6, 0, 0.5" up="0, 0, -1"/></transform>
        <rgb name="intensity" value="50"/><float name="cutoff_angle" value="30"/><float name="beam_width" value="20"/>
        <texture name="texture" type="bitmap"><string name="filename" value="../data/pattern.bmp"/></texture>
    </emitter>
</scene>
