<!-- at: photonmapper" | msg: photonmapper does not render participating media; use sppm -->
<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 0, -5" target="0, 0, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film>
    </sensor>
    <medium type="homogeneous" id="fog"><rgb name="sigma_t" value="1"/><rgb name="albedo" value="0.5"/></medium>
    <shape type="sphere"><bsdf type="null"/><ref name="interior" id="fog"/></shape>
    <emitter type="point"><point name="position" x="0" y="2" z="0"/></emitter>
    <integrator type="photonmapper"/>
</scene>
