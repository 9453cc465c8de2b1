<!-- An orthographic camera whose to_world scale makes the image 5 × 4 scene units. -->
<scene version="3.0.0">
	<default name="extent" value="2.5"/>
	<include filename="objects.xml"/>
	<sensor type="orthographic">
		<transform name="to_world">
			<scale x="$extent" y="$extent"/>
			<lookat origin="0, 3, 6" target="0, 0.5, 0" up="0, 1, 0"/>
		</transform>
		<film type="hdrfilm">
			<integer name="width" value="64"/>
			<integer name="height" value="64"/>
		</film>
	</sensor>
</scene>
