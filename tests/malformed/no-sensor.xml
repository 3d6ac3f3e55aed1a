<!-- at: <scene | msg: no <sensor> -->
<scene version="3.0.0">
    <emitter type="point"><point name="position" x="0" y="2" z="0"/></emitter>
    <shape type="cube"/>
</scene>
