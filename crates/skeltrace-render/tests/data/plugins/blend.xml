<!-- Textures and BSDF combinators under a sky (constant) and a disk area light: a floor slab
     whose blendbsdf mixes diffuse and a rough conductor by a checkerboard weight, a sphere
     with an sRGB bitmap reflectance (tiles.png), and a cut-out pane (mask with a bitmap
     opacity, mask.png) whose two faces are different BSDFs (twosided; the camera sees the
     back, a Beckmann rough plastic). Both images are
     written by scripts/mitsuba_plugin_reference.py. -->
<scene version="3.0.0">
	<default name="weight0" value="0.1"/>
	<default name="weight1" value="0.8"/>
	<include filename="room.xml"/>
	<emitter type="constant">
		<rgb name="radiance" value="0.35, 0.4, 0.5"/>
	</emitter>
	<shape type="disk">
		<transform name="to_world">
			<scale value="0.6"/>
			<rotate x="1" angle="70"/>
			<translate x="-0.8" y="3.2" z="1.5"/>
		</transform>
		<emitter type="area">
			<rgb name="radiance" value="9, 8.5, 8"/>
		</emitter>
	</shape>
	<shape type="cube">
		<transform name="to_world">
			<scale x="1.6" y="0.05" z="1.2"/>
			<translate x="0.5" y="0.05" z="-0.3"/>
		</transform>
		<bsdf type="blendbsdf">
			<texture type="checkerboard" name="weight">
				<float name="color0" value="$weight0"/>
				<float name="color1" value="$weight1"/>
				<transform name="to_uv"><scale x="4" y="4"/></transform>
			</texture>
			<bsdf type="diffuse">
				<rgb name="reflectance" value="0.75, 0.7, 0.6"/>
			</bsdf>
			<bsdf type="roughconductor">
				<string name="distribution" value="ggx"/>
				<float name="alpha" value="0.25"/>
				<string name="material" value="Au"/>
			</bsdf>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="0.9" y="0.7" z="-0.4"/>
		<float name="radius" value="0.6"/>
		<bsdf type="diffuse">
			<texture type="bitmap" name="reflectance">
				<string name="filename" value="tiles.png"/>
			</texture>
		</bsdf>
	</shape>
	<shape type="rectangle">
		<transform name="to_world">
			<scale x="0.75" y="0.75"/>
			<rotate y="1" angle="205"/>
			<translate x="-1.0" y="0.8" z="0.6"/>
		</transform>
		<bsdf type="mask">
			<texture type="bitmap" name="opacity">
				<string name="filename" value="mask.png"/>
			</texture>
			<bsdf type="twosided">
				<bsdf type="diffuse">
					<rgb name="reflectance" value="0.2, 0.7, 0.3"/>
				</bsdf>
				<bsdf type="roughplastic">
					<string name="distribution" value="beckmann"/>
					<float name="alpha" value="0.15"/>
					<rgb name="diffuse_reflectance" value="0.8, 0.3, 0.6"/>
				</bsdf>
			</bsdf>
		</bsdf>
	</shape>
</scene>
