<?xaar deltBBBIIIIn<boxcklash. Stan<?m" xm:slnspncq"rm=df.,m"ore them. -->
<robot ncm="rdf.pyMm":axial_um="spherical"m="rdf.m" xmlns="rdf.pyZero joint.104"/></inertial>
    <vua >n"1"?><robot 


> $
 00" </robot>