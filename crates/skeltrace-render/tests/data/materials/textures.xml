<!-- Textures on six panels facing the camera, uv 1.5 times larger than the texture and
     offset by a quarter so that the wrap modes show at the edges: tiles.png (sRGB) with
     repeat/bilinear, mirror/nearest and clamp/bilinear, tiles.png raw, photo.jpg (sRGB)
     bilinear, and a shifted checkerboard. On the floor, an aluminium plate whose GGX
     roughness is read from roughness.png. Lit by an area light in front and a dim sky. -->
<scene version="3.0.0">
	<default name="wrap_first" value="repeat"/>
	<include filename="room.xml"/>
	<emitter type="constant"><rgb name="radiance" value="0.15, 0.15, 0.18"/></emitter>
	<shape type="rectangle">
		<boolean name="flip_normals" value="true"/>
		<transform name="to_world">
			<scale x="1.5" y="0.5"/>
			<rotate x="1" angle="-60"/>
			<translate y="3.4" z="2.2"/>
		</transform>
		<emitter type="area"><rgb name="radiance" value="6, 6, 6"/></emitter>
	</shape>
	<shape type="rectangle">
		<transform name="to_world">
			<scale value="0.55"/>
			<translate x="-1.25" y="1.85" z="-1.2"/>
		</transform>
		<bsdf type="diffuse">
			<texture type="bitmap" name="reflectance">
				<string name="filename" value="tiles.png"/>
				<string name="wrap_mode" value="$wrap_first"/>
				<transform name="to_uv"><scale value="1.5"/><translate x="-0.25" y="-0.25"/></transform>
			</texture>
		</bsdf>
	</shape>
	<shape type="rectangle">
		<transform name="to_world">
			<scale value="0.55"/>
			<translate x="0" y="1.85" z="-1.2"/>
		</transform>
		<bsdf type="diffuse">
			<texture type="bitmap" name="reflectance">
				<string name="filename" value="tiles.png"/>
				<string name="wrap_mode" value="mirror"/>
				<string name="filter_type" value="nearest"/>
				<transform name="to_uv"><scale value="1.5"/><translate x="-0.25" y="-0.25"/></transform>
			</texture>
		</bsdf>
	</shape>
	<shape type="rectangle">
		<transform name="to_world">
			<scale value="0.55"/>
			<translate x="1.25" y="1.85" z="-1.2"/>
		</transform>
		<bsdf type="diffuse">
			<texture type="bitmap" name="reflectance">
				<string name="filename" value="tiles.png"/>
				<string name="wrap_mode" value="clamp"/>
				<transform name="to_uv"><scale value="1.5"/><translate x="-0.25" y="-0.25"/></transform>
			</texture>
		</bsdf>
	</shape>
	<shape type="rectangle">
		<transform name="to_world">
			<scale value="0.55"/>
			<translate x="-1.25" y="0.65" z="-1.2"/>
		</transform>
		<bsdf type="diffuse">
			<texture type="bitmap" name="reflectance">
				<string name="filename" value="tiles.png"/>
				<boolean name="raw" value="true"/>
				<transform name="to_uv"><scale value="1.5"/><translate x="-0.25" y="-0.25"/></transform>
			</texture>
		</bsdf>
	</shape>
	<shape type="rectangle">
		<transform name="to_world">
			<scale value="0.55"/>
			<translate x="0" y="0.65" z="-1.2"/>
		</transform>
		<bsdf type="diffuse">
			<texture type="bitmap" name="reflectance">
				<string name="filename" value="photo.jpg"/>
				<transform name="to_uv"><scale value="1.5"/><translate x="-0.25" y="-0.25"/></transform>
			</texture>
		</bsdf>
	</shape>
	<shape type="rectangle">
		<transform name="to_world">
			<scale value="0.55"/>
			<translate x="1.25" y="0.65" z="-1.2"/>
		</transform>
		<bsdf type="diffuse">
			<texture type="checkerboard" name="reflectance">
				<rgb name="color0" value="0.85, 0.8, 0.7"/>
				<rgb name="color1" value="0.1, 0.2, 0.35"/>
				<transform name="to_uv"><scale x="3" y="2"/><translate x="0.2" y="0.1"/></transform>
			</texture>
		</bsdf>
	</shape>
	<shape type="rectangle">
		<transform name="to_world">
			<scale x="2" y="0.9"/>
			<rotate x="1" angle="-90"/>
			<translate y="0.01" z="0.6"/>
		</transform>
		<bsdf type="roughconductor">
			<string name="material" value="Al"/>
			<string name="distribution" value="ggx"/>
			<texture type="bitmap" name="alpha">
				<string name="filename" value="roughness.png"/>
				<boolean name="raw" value="true"/>
				<transform name="to_uv"><scale x="3" y="1"/></transform>
			</texture>
		</bsdf>
	</shape>
</scene>
