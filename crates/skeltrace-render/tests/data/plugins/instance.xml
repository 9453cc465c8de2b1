<!-- Instancing: a group of a cube, a sphere and a cylinder, instanced three times (rotated,
     scaled, translated), under a sky and a directional light. -->
<scene version="3.0.0">
	<default name="scale" value="1.3"/>
	<include filename="room.xml"/>
	<emitter type="constant">
		<rgb name="radiance" value="0.5, 0.55, 0.6"/>
	</emitter>
	<emitter type="directional">
		<vector name="direction" value="-0.4, -1, -0.6"/>
		<rgb name="irradiance" value="1.5, 1.4, 1.2"/>
	</emitter>
	<shape type="shapegroup" id="group">
		<shape type="cube">
			<transform name="to_world">
				<scale x="0.3" y="0.3" z="0.3"/>
				<translate y="0.3"/>
			</transform>
			<bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.6, 0.3"/></bsdf>
		</shape>
		<shape type="sphere">
			<point name="center" x="0" y="0.85" z="0"/>
			<float name="radius" value="0.25"/>
			<bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.3, 0.2"/></bsdf>
		</shape>
		<shape type="cylinder">
			<point name="p0" x="0.3" y="0.1" z="0.3"/>
			<point name="p1" x="0.6" y="0.9" z="0.3"/>
			<float name="radius" value="0.08"/>
			<bsdf type="diffuse"><rgb name="reflectance" value="0.3, 0.3, 0.8"/></bsdf>
		</shape>
	</shape>
	<shape type="instance">
		<ref id="group"/>
		<transform name="to_world">
			<translate x="-1.3" z="0.2"/>
		</transform>
	</shape>
	<shape type="instance">
		<ref id="group"/>
		<transform name="to_world">
			<rotate y="1" angle="70"/>
			<scale value="$scale"/>
			<translate x="0.2" z="-0.6"/>
		</transform>
	</shape>
	<shape type="instance">
		<ref id="group"/>
		<transform name="to_world">
			<rotate z="1" angle="-20"/>
			<scale value="0.8"/>
			<translate x="1.5" y="0.1" z="0.6"/>
		</transform>
	</shape>
</scene>
