<!-- at: 40"/></film> | msg: 'crop_width' must be between 1 and 8, but is 40 -->
<scene version="3.0.0">
    <sensor type="perspective">
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="crop_width" value="40"/></film>
    </sensor>
    <emitter type="point"><point name="position" x="0" y="2" z="0"/></emitter>
</scene>
