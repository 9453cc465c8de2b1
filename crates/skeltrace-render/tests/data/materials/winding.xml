<!-- Meshes whose triangles wind against their outward vertex normals, as exported files
     often do: what faces out is what the shading normals say (in Mitsuba, the one-sided
     BSDFs and area lights follow the shading frame; only the ray offsets use the winding).
     A one-sided rough plastic PLY blob, a rough copper OBJ torus and an emitting PLY lamp,
     all three reversed. -->
<scene version="3.0.0">
	<default name="blob_face_normals" value="false"/>
	<include filename="room.xml"/>
	<emitter type="constant"><rgb name="radiance" value="0.2, 0.2, 0.2"/></emitter>
	<shape type="ply">
		<string name="filename" value="lamp_reversed.ply"/>
		<transform name="to_world">
			<scale value="0.45"/>
			<translate x="0.2" y="2.5" z="0"/>
		</transform>
		<emitter type="area"><rgb name="radiance" value="4, 3.6, 3.1"/></emitter>
	</shape>
	<shape type="ply">
		<string name="filename" value="blob_reversed.ply"/>
		<boolean name="face_normals" value="$blob_face_normals"/>
		<transform name="to_world">
			<rotate y="1" angle="30"/>
			<scale value="0.6"/>
			<translate x="-1.3" y="0.7" z="0.2"/>
		</transform>
		<bsdf type="roughplastic">
			<float name="alpha" value="0.1"/>
			<rgb name="diffuse_reflectance" value="0.2, 0.5, 0.8"/>
		</bsdf>
	</shape>
	<shape type="obj">
		<string name="filename" value="torus_reversed.obj"/>
		<transform name="to_world">
			<rotate x="1" angle="50"/>
			<scale value="0.55"/>
			<translate x="1.2" y="0.7" z="0.2"/>
		</transform>
		<bsdf type="roughconductor">
			<string name="material" value="Cu"/>
			<float name="alpha" value="0.15"/>
		</bsdf>
	</shape>
</scene>
