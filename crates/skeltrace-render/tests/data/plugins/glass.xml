<!-- Glass lit by a point light and a spherical area light: a rough dielectric sphere (GGX), a
     smooth dielectric sphere and a thin dielectric pane in front of a checkered cube, so that
     paths cross several interfaces (max_depth 6). -->
<scene version="3.0.0">
	<default name="rough_ior" value="1.5"/>
	<default name="max_depth" value="6"/>
	<include filename="room.xml"/>
	<emitter type="point">
		<point name="position" x="-1.5" y="3.2" z="2.2"/>
		<rgb name="intensity" value="12, 11, 9"/>
	</emitter>
	<shape type="sphere">
		<point name="center" x="1.6" y="2.6" z="0.8"/>
		<float name="radius" value="0.45"/>
		<emitter type="area">
			<rgb name="radiance" value="8, 8.5, 10"/>
		</emitter>
	</shape>
	<shape type="sphere">
		<point name="center" x="-1.1" y="0.6" z="0.2"/>
		<float name="radius" value="0.6"/>
		<bsdf type="roughdielectric">
			<string name="distribution" value="ggx"/>
			<float name="alpha" value="0.2"/>
			<float name="int_ior" value="$rough_ior"/>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="0.9" y="0.5" z="0.6"/>
		<float name="radius" value="0.5"/>
		<bsdf type="dielectric">
			<float name="int_ior" value="1.5"/>
			<rgb name="specular_transmittance" value="0.9, 0.95, 1"/>
		</bsdf>
	</shape>
	<shape type="rectangle">
		<transform name="to_world">
			<scale x="0.7" y="0.6"/>
			<rotate y="1" angle="-20"/>
			<translate x="0.1" y="0.6" z="1.4"/>
		</transform>
		<bsdf type="thindielectric">
			<float name="int_ior" value="1.5"/>
		</bsdf>
	</shape>
	<shape type="cube">
		<transform name="to_world">
			<scale value="0.4"/>
			<rotate y="1" angle="30"/>
			<translate x="0.1" y="0.4" z="-0.9"/>
		</transform>
		<bsdf type="diffuse">
			<texture type="checkerboard" name="reflectance">
				<rgb name="color0" value="0.8, 0.7, 0.2"/>
				<rgb name="color1" value="0.1, 0.2, 0.6"/>
				<transform name="to_uv"><scale x="3" y="3"/></transform>
			</texture>
		</bsdf>
	</shape>
</scene>
