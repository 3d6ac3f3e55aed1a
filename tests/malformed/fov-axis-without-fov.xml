<!-- at: <string name="fov_axis" | msg: 'fov_axis' applies only to 'fov' -->
<scene version="3.0.0">
    <sensor type="perspective">
        <string name="fov_axis" value="y"/>
    </sensor>
    <emitter type="point"><point name="position" x="0" y="2" z="0"/></emitter>
</scene>
