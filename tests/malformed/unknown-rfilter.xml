<!-- at: sinc" | msg: rfilter plugin 'sinc' is not supported -->
<scene version="3.0.0">
    <sensor type="perspective">
        <film type="hdrfilm"><rfilter type="sinc"/></film>
    </sensor>
    <emitter type="point"><point name="position" x="0" y="2" z="0"/></emitter>
</scene>
