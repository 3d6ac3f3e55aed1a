<!-- at: 0"/></film> | msg: 'width' must be between 1 -->
<scene version="3.0.0">
    <sensor type="perspective">
        <film type="hdrfilm"><integer name="width" value="0"/></film>
    </sensor>
    <emitter type="point"><point name="position" x="0" y="2" z="0"/></emitter>
</scene>
