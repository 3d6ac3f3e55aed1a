<!-- at: nowhere.xml | msg: included file 'nowhere.xml' not found -->
<scene version="3.0.0">
    <include filename="nowhere.xml"/>
</scene>
