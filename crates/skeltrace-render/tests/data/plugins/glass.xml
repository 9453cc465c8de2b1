<!-- Glass lit by a point light and a spherical area light: a rough dielectric sphere (GGX) in
     front of a checkered cube, whose refracted image moves with the IOR, a smooth dielectric
     sphere (its reflection textured) and a thin dielectric pane, so that paths cross several interfaces (max_depth 6). -->
<scene version="3.0.0">
	<default name="rough_ior" value="1.5"/>
	<default name="max_depth" value="6"/>
	<include filename="room.xml"/>
	<emitter type="point">
		<point name="position" x="-1.5" y="3.2" z="2.2"/>
		<rgb name="intensity" value="12, 11, 9"/>
	</emitter>
	<shape type="sphere">
		<point name="center" x="2.0" y="3.6" z="2.4"/>
		<float name="radius" value="0.8"/>
		<emitter type="area">
			<rgb name="radiance" value="4, 4.3, 5"/>
		</emitter>
	</shape>
	<shape type="sphere">
		<point name="center" x="-0.9" y="0.6" z="0.7"/>
		<float name="radius" value="0.6"/>
		<bsdf type="roughdielectric">
			<string name="distribution" value="ggx"/>
			<float name="alpha" value="0.1"/>
			<float name="int_ior" value="$rough_ior"/>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="0.9" y="0.5" z="0.6"/>
		<float name="radius" value="0.5"/>
		<bsdf type="dielectric">
			<float name="int_ior" value="1.5"/>
			<rgb name="specular_transmittance" value="0.9, 0.95, 1"/>
			<texture type="checkerboard" name="specular_reflectance">
				<rgb name="color0" value="1, 1, 1"/>
				<rgb name="color1" value="0.2, 0.5, 1"/>
				<transform name="to_uv"><scale x="6" y="3"/></transform>
			</texture>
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
			<scale value="0.5"/>
			<rotate y="1" angle="30"/>
			<translate x="-0.9" y="0.5" z="-0.9"/>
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
