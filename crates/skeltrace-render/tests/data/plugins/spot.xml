<!-- A spot light from above and in front, aimed at the foot of the wall: its beam and its
     soft edge (between beam_width and cutoff_angle) lie on the floor and the wall, around a
     sphere's shadow. A second, narrow spot with the default beam width lights the
     sphere's top. -->
<scene version="3.0.0">
	<default name="beam_width" value="14"/>
	<include filename="room.xml"/>
	<emitter type="spot">
		<transform name="to_world">
			<lookat origin="0.5, 3.5, 2.5" target="-0.2, 0, -1.5" up="0, 1, 0"/>
		</transform>
		<rgb name="intensity" value="30, 28, 24"/>
		<float name="cutoff_angle" value="32"/>
		<float name="beam_width" value="$beam_width"/>
	</emitter>
	<emitter type="spot">
		<transform name="to_world">
			<lookat origin="-2, 3, 1" target="0.3, 0.6, -0.3" up="0, 1, 0"/>
		</transform>
		<rgb name="intensity" value="6, 10, 14"/>
		<float name="cutoff_angle" value="12"/>
	</emitter>
	<shape type="sphere">
		<point name="center" x="0.3" y="0.5" z="-0.3"/>
		<float name="radius" value="0.5"/>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.8, 0.8"/></bsdf>
	</shape>
</scene>
