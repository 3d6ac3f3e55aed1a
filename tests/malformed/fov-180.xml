<!-- at: 180" | msg: field of view must be between 0 and 180 -->
<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="180"/>
    </sensor>
    <emitter type="point"><point name="position" x="0" y="2" z="0"/></emitter>
</scene>
