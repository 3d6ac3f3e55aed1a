<!-- at: <lookat | msg: distinct origin and target -->
<scene version="3.0.0">
    <sensor type="perspective">
        <transform name="to_world"><lookat origin="1, 1, 1" target="1, 1, 1"/></transform>
    </sensor>
    <emitter type="point"><point name="position" x="0" y="2" z="0"/></emitter>
</scene>
