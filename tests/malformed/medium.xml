<!-- at: 1.5"/> | msg: albedo must lie in [0, 1] -->
<scene version="3.0.0">
    <sensor type="perspective">
        <transform name="to_world"><lookat origin="0, 0, -5" target="0, 0, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film>
    </sensor>
    <emitter type="point"><point name="position" x="0" y="2" z="0"/></emitter>
    <medium type="homogeneous" id="fog"><rgb name="albedo" value="1.5"/></medium>
</scene>
