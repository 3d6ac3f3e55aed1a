<!-- at: -1" | msg: 'near_clip' must be positive -->
<scene version="3.0.0">
    <sensor type="perspective">
        <float name="near_clip" value="-1"/>
    </sensor>
    <emitter type="point"><point name="position" x="0" y="2" z="0"/></emitter>
</scene>
