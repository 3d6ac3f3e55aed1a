<!-- at: no-such.vol | msg: not found -->
<scene version="3.0.0">
    <sensor type="perspective">
        <transform name="to_world"><lookat origin="0, 0, -5" target="0, 0, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film>
    </sensor>
    <emitter type="point"><point name="position" x="0" y="2" z="0"/></emitter>
    <medium type="heterogeneous" id="smoke"><volume type="gridvolume" name="sigma_t"><string name="filename" value="no-such.vol"/></volume></medium>
</scene>
