<!-- at: 1.5" | msg: not an integer -->
<scene version="3.0.0">
    <sensor type="perspective">
        <film type="hdrfilm"><integer name="width" value="1.5"/></film>
    </sensor>
    <emitter type="point"><point name="position" x="0" y="2" z="0"/></emitter>
</scene>
