<!-- at: include-loop.xml" | msg: includes itself -->
<scene version="3.0.0">
    <include filename="include-loop.xml"/>
</scene>
