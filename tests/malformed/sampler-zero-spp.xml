<!-- at: 0"/></sampler> | msg: 'sample_count' must be between 1 -->
<scene version="3.0.0">
    <sensor type="perspective">
        <sampler type="independent"><integer name="sample_count" value="0"/></sampler>
    </sensor>
    <emitter type="point"><point name="position" x="0" y="2" z="0"/></emitter>
</scene>
