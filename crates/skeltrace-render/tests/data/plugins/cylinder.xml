<!-- Cylinders: a slanted, textured open tube whose inside shows (two-sided BSDF), one placed
     by to_world, and an emitting tube above the camera, out of view (an area light sampled on
     the cylinder), as the only light. -->
<scene version="3.0.0">
	<default name="radius" value="0.45"/>
	<default name="light_radius" value="0.15"/>
	<include filename="room.xml"/>
	<shape type="cylinder">
		<point name="p0" x="-1.6" y="0.45" z="0.6"/>
		<point name="p1" x="0.2" y="0.8" z="-0.2"/>
		<float name="radius" value="$radius"/>
		<bsdf type="twosided">
			<bsdf type="diffuse">
				<texture type="checkerboard" name="reflectance">
					<rgb name="color0" value="0.8, 0.75, 0.2"/>
					<rgb name="color1" value="0.1, 0.3, 0.7"/>
					<transform name="to_uv"><scale x="4" y="2"/></transform>
				</texture>
			</bsdf>
		</bsdf>
	</shape>
	<shape type="cylinder">
		<float name="radius" value="0.5"/>
		<transform name="to_world">
			<scale x="1" y="1" z="0.8"/>
			<rotate x="1" angle="-90"/>
			<translate x="1.2" y="0" z="-0.6"/>
		</transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.3, 0.3"/></bsdf>
	</shape>
	<shape type="cylinder">
		<point name="p0" x="-2" y="3.2" z="3"/>
		<point name="p1" x="2" y="3.2" z="3"/>
		<float name="radius" value="$light_radius"/>
		<emitter type="area">
			<rgb name="radiance" value="6, 5.5, 5"/>
		</emitter>
	</shape>
</scene>
