<!-- at: @5:1 | msg: malformed XML -->
<scene version="3.0.0">
    <shape type="cube">
    <bsdf type="diffuse"/>
</scene>
