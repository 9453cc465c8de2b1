<!-- Meshes: a binary PLY blob and an OBJ torus (vertex normals and uvs, checkerboarded so
     that the uvs show), each once smooth and once with face_normals (the OBJ's second copy
     also keeps its texture coordinates unflipped: flip_tex_coords false); a textured cube
     and disk against the wall; an OBJ torus of non-planar quads without normals (fan
     triangulation, computed vertex normals) under a nonlinear rough plastic. Two one-sided
     area lights face down only through flip_normals: a rectangle and an OBJ hexagon, both
     facing up as written. A coarse PLY lamp with vertex normals, which Mitsuba's area
     light sampling uses (its pdf takes the cosine to the shading normal). -->
<scene version="3.0.0">
	<default name="lamp_face_normals" value="false"/>
	<include filename="room.xml"/>
	<texture type="checkerboard" id="checks">
		<rgb name="color0" value="0.8, 0.75, 0.2"/>
		<rgb name="color1" value="0.15, 0.3, 0.7"/>
		<transform name="to_uv"><scale x="6" y="4"/></transform>
	</texture>
	<bsdf type="plastic" id="checked_plastic">
		<ref name="diffuse_reflectance" id="checks"/>
	</bsdf>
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
		<string name="filename" value="hexagon.obj"/>
		<boolean name="flip_normals" value="true"/>
		<transform name="to_world">
			<scale value="0.4"/>
			<translate x="-1.6" y="2.6" z="0.8"/>
		</transform>
		<emitter type="area"><rgb name="radiance" value="3, 5, 8"/></emitter>
	</shape>
	<shape type="ply">
		<string name="filename" value="lamp.ply"/>
		<boolean name="face_normals" value="$lamp_face_normals"/>
		<transform name="to_world">
			<scale value="0.25"/>
			<translate x="1.5" y="2.6" z="-1.2"/>
		</transform>
		<emitter type="area"><rgb name="radiance" value="5, 3, 2"/></emitter>
	</shape>
	<shape type="ply">
		<string name="filename" value="blob.ply"/>
		<boolean name="face_normals" value="false"/>
		<transform name="to_world">
			<rotate y="1" angle="30"/>
			<scale value="0.5"/>
			<translate x="-1.7" y="0.55" z="0.6"/>
		</transform>
		<ref id="checked_plastic"/>
	</shape>
	<shape type="ply">
		<string name="filename" value="blob.ply"/>
		<boolean name="face_normals" value="true"/>
		<transform name="to_world">
			<rotate y="1" angle="30"/>
			<scale value="0.5"/>
			<translate x="-0.55" y="0.55" z="0.8"/>
		</transform>
		<ref id="checked_plastic"/>
	</shape>
	<shape type="obj">
		<string name="filename" value="torus.obj"/>
		<transform name="to_world">
			<rotate x="1" angle="50"/>
			<scale value="0.45"/>
			<translate x="0.6" y="0.6" z="0.8"/>
		</transform>
		<bsdf type="roughplastic">
			<float name="alpha" value="0.15"/>
			<ref name="diffuse_reflectance" id="checks"/>
		</bsdf>
	</shape>
	<shape type="obj">
		<string name="filename" value="torus.obj"/>
		<boolean name="face_normals" value="true"/>
		<boolean name="flip_tex_coords" value="false"/>
		<transform name="to_world">
			<rotate x="1" angle="50"/>
			<scale value="0.45"/>
			<translate x="1.75" y="0.6" z="0.6"/>
		</transform>
		<ref id="checked_plastic"/>
	</shape>
	<shape type="cube">
		<transform name="to_world">
			<rotate y="1" angle="35"/>
			<rotate x="1" angle="20"/>
			<scale x="0.4" y="0.4" z="0.4"/>
			<translate x="-1.1" y="1.7" z="-1.8"/>
		</transform>
		<bsdf type="diffuse">
			<texture type="bitmap" name="reflectance">
				<string name="filename" value="tiles.png"/>
				<string name="filter_type" value="nearest"/>
			</texture>
		</bsdf>
	</shape>
	<shape type="obj">
		<string name="filename" value="torus_quads.obj"/>
		<transform name="to_world">
			<rotate x="1" angle="70"/>
			<scale value="0.35"/>
			<translate x="2.0" y="1.7" z="-1.6"/>
		</transform>
		<bsdf type="roughplastic">
			<float name="alpha" value="0.1"/>
			<boolean name="nonlinear" value="true"/>
			<ref name="diffuse_reflectance" id="checks"/>
		</bsdf>
	</shape>
	<shape type="disk">
		<transform name="to_world">
			<scale value="0.7"/>
			<rotate x="1" angle="-15"/>
			<translate x="1.0" y="1.3" z="-2.4"/>
		</transform>
		<bsdf type="diffuse">
			<texture type="checkerboard" name="reflectance">
				<rgb name="color0" value="0.9, 0.3, 0.2"/>
				<rgb name="color1" value="0.2, 0.8, 0.4"/>
				<transform name="to_uv"><scale x="4" y="6"/></transform>
			</texture>
		</bsdf>
	</shape>
</scene>
