<!-- at: -1"/></rfilter> | msg: 'radius' must be positive -->
<scene version="3.0.0">
    <sensor type="perspective">
        <film type="hdrfilm"><rfilter type="tent"><float name="radius" value="-1"/></rfilter></film>
    </sensor>
    <emitter type="point"><point name="position" x="0" y="2" z="0"/></emitter>
</scene>
