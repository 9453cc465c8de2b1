<!-- What the material agreement scenes (tests/materials_mitsuba.rs) share: the path tracer, a
     64 × 64 perspective camera, and a grey floor with a back wall. Each scene includes this
     file and adds its lights and objects. -->
<scene version="3.0.0">
	<default name="max_depth" value="4"/>
	<integrator type="path">
		<integer name="max_depth" value="$max_depth"/>
	</integrator>
	<sensor type="perspective">
		<float name="fov" value="45"/>
		<transform name="to_world">
			<lookat origin="0, 2.2, 6" target="0, 0.7, 0" up="0, 1, 0"/>
		</transform>
		<film type="hdrfilm">
			<integer name="width" value="64"/>
			<integer name="height" value="64"/>
		</film>
	</sensor>
	<shape type="rectangle">
		<transform name="to_world">
			<scale x="4" y="4"/>
			<rotate x="1" angle="-90"/>
		</transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.55"/></bsdf>
	</shape>
	<shape type="rectangle">
		<transform name="to_world">
			<scale x="4" y="3"/>
			<translate y="3" z="-2.5"/>
		</transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.55, 0.6"/></bsdf>
	</shape>
</scene>
