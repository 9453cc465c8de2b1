<!-- A perspective camera whose film shows a 40 × 32 window of its 64 × 64 frame. -->
<scene version="3.0.0">
	<default name="crop_offset_x" value="14"/>
	<include filename="objects.xml"/>
	<sensor type="perspective">
		<float name="fov" value="40"/>
		<transform name="to_world">
			<lookat origin="0, 1.6, 6.5" target="0, 0.6, 0" up="0, 1, 0"/>
		</transform>
		<film type="hdrfilm">
			<integer name="width" value="64"/>
			<integer name="height" value="64"/>
			<integer name="crop_offset_x" value="$crop_offset_x"/>
			<integer name="crop_offset_y" value="22"/>
			<integer name="crop_width" value="40"/>
			<integer name="crop_height" value="32"/>
		</film>
	</sensor>
</scene>
