<!-- at: pssmlt" | msg: integrator plugin 'pssmlt' is not supported -->
<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 0, -5" target="0, 0, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film>
    </sensor>
    <emitter type="point"><point name="position" x="0" y="2" z="0"/></emitter>
    <integrator type="pssmlt"/>
</scene>
