<!-- at: 600" | msg: 'crop_offset_y' must be between 0 and 7, but is 600 -->
<scene version="3.0.0">
    <sensor type="orthographic">
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/><integer name="crop_offset_y" value="600"/></film>
    </sensor>
    <emitter type="point"><point name="position" x="0" y="2" z="0"/></emitter>
</scene>
