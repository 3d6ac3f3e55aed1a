<!-- at: <sceen | msg: root must be <scene> -->
<sceen version="3.0.0"/>
