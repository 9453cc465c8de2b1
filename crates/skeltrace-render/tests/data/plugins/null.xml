<!-- Invisible surfaces: a large sphere with the null BSDF encloses a diffuse cube, and a
     null rectangle stands in front of the camera, under a sky. Light passes straight
     through both, but (as in Mitsuba) each crossing counts toward max_depth and shadow rays
     stop at them, so the cube and floor inside the sphere receive light only through
     BSDF-sampled paths. -->
<scene version="3.0.0">
	<default name="null_bsdf" value="null"/>
	<include filename="room.xml"/>
	<emitter type="constant">
		<rgb name="radiance" value="0.6, 0.7, 0.8"/>
	</emitter>
	<shape type="sphere">
		<point name="center" x="0" y="0.5" z="0"/>
		<float name="radius" value="1.2"/>
		<bsdf type="$null_bsdf"/>
	</shape>
	<shape type="rectangle">
		<transform name="to_world">
			<scale x="0.8" y="0.8"/>
			<translate x="1.5" y="1" z="3"/>
		</transform>
		<bsdf type="$null_bsdf"/>
	</shape>
	<shape type="cube">
		<transform name="to_world">
			<scale value="0.4"/>
			<rotate y="1" angle="30"/>
			<translate x="0.2" y="0.4" z="0"/>
		</transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.5, 0.1"/></bsdf>
	</shape>
</scene>
