<!-- A directional light from the upper left casting the shadows of a sphere and a cube on
     the floor and the wall. -->
<scene version="3.0.0">
	<default name="direction" value="0.6, -1, -0.5"/>
	<include filename="room.xml"/>
	<emitter type="directional">
		<vector name="direction" value="$direction"/>
		<rgb name="irradiance" value="2.5, 2.3, 2.0"/>
	</emitter>
	<shape type="sphere">
		<point name="center" x="-0.8" y="0.6" z="0.3"/>
		<float name="radius" value="0.6"/>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.2, 0.15"/></bsdf>
	</shape>
	<shape type="cube">
		<transform name="to_world">
			<scale value="0.45"/>
			<rotate y="1" angle="25"/>
			<translate x="1" y="0.45" z="-0.5"/>
		</transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.15, 0.3, 0.8"/></bsdf>
	</shape>
</scene>
