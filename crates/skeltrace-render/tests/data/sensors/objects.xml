<!-- The shapes and light of the sensor agreement scenes (tests/sensors_mitsuba.rs): a
     checkerboard floor and three diffuse objects at different depths under a constant sky.
     Each sensor scene includes this file. (No area light: with both an area light and the
     sky, skeltrace renders this scene 0.07% brighter than Mitsuba, a bias outside the
     sensors that would hide theirs.) -->
<scene version="3.0.0">
	<default name="max_depth" value="3"/>
	<integrator type="path">
		<integer name="max_depth" value="$max_depth"/>
	</integrator>
	<emitter type="constant">
		<rgb name="radiance" value="0.6, 0.7, 0.8"/>
	</emitter>
	<shape type="rectangle">
		<transform name="to_world">
			<scale x="6" y="6"/>
			<rotate x="1" angle="-90"/>
		</transform>
		<bsdf type="diffuse">
			<texture type="checkerboard" name="reflectance">
				<rgb name="color0" value="0.8, 0.8, 0.75"/>
				<rgb name="color1" value="0.1, 0.1, 0.12"/>
				<transform name="to_uv"><scale x="6" y="6"/></transform>
			</texture>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="-1.1" y="0.5" z="2"/>
		<float name="radius" value="0.5"/>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.15, 0.1"/></bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="0.1" y="0.7" z="0"/>
		<float name="radius" value="0.7"/>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.15, 0.7, 0.2"/></bsdf>
	</shape>
	<shape type="cube">
		<transform name="to_world">
			<scale value="0.5"/>
			<rotate y="1" angle="30"/>
			<translate x="1.4" y="0.5" z="-2"/>
		</transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.2, 0.8"/></bsdf>
	</shape>
</scene>
