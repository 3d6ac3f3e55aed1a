<!-- at: <shape type="obj"> | msg: makes vertex 0 non-finite -->
<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 0, -5" target="0, 0, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film>
    </sensor>
    <emitter type="point"><point name="position" x="0" y="2" z="0"/></emitter>
    <shape type="obj"><string name="filename" value="data/huge-vertex.obj"/><transform name="to_world"><translate x="3e38"/></transform></shape>
</scene>
