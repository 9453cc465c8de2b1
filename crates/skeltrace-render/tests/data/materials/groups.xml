<!-- An OBJ without normals, of three groups (g and usemtl), which Mitsuba's obj shape loads
     as one mesh: the vertex normals it computes are smooth across the groups' borders. A
     large torus of non-planar quads under a smooth-ish copper, whose highlights show the
     normals. -->
<scene version="3.0.0">
	<default name="alpha" value="0.05"/>
	<include filename="room.xml"/>
	<emitter type="constant"><rgb name="radiance" value="0.3, 0.3, 0.3"/></emitter>
	<shape type="rectangle">
		<boolean name="flip_normals" value="true"/>
		<transform name="to_world">
			<scale x="0.8" y="0.6"/>
			<rotate x="1" angle="-90"/>
			<translate x="0.6" y="3.2" z="1"/>
		</transform>
		<emitter type="area"><rgb name="radiance" value="16, 15, 13"/></emitter>
	</shape>
	<shape type="obj">
		<string name="filename" value="torus_quads.obj"/>
		<transform name="to_world">
			<rotate x="1" angle="60"/>
			<scale value="1.1"/>
			<translate y="1" z="0.3"/>
		</transform>
		<bsdf type="roughconductor">
			<string name="material" value="Cu"/>
			<float name="alpha" value="$alpha"/>
		</bsdf>
	</shape>
</scene>
